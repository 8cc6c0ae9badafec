"""The study's side of a run: scenarios and their schema, the arms and their matrices, signals, the closed
loop of the project's FMUs, one run and its KPIs. It runs on the engine (harness.cosim)."""
