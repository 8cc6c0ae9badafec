"""The co-simulation core: FMUs, the master, scenarios, signals, one run, its KPIs."""
