"""The co-simulation engine: FMI instances, model information, diagrams, the plan, the master and its
two stepping loops, the fixed choices. Arm- and study-agnostic: it imports nothing else of the harness."""
