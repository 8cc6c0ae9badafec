"""Co-simulation master, scenarios, campaigns and reports for the arm-controller study."""
