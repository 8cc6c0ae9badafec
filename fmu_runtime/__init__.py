"""The FMU runtime every FMU of this project ships: the declarations, the error latch, the FMI state
machine, value access, the FMU state and the model-description writer, on pythonfmu / pythonfmu3.

Plain Python (math, cmath and the standard library): it never imports the harness, numpy or scipy,
nor the arm models (plant_fmu, controller_fmus), which build on it.
"""
