"""The FMI version the FMU runtime is built for: read once, by fmu_base, at import.

"2.0" here, in the source tree (and so in every FMI 2.0 FMU, which ships
this file as is). harness.fmus.build writes FMI_VERSION = "3.0" into the
copy it ships in each FMI 3.0 FMU; fmu_base then builds on pythonfmu3's
Fmi3Slave instead of pythonfmu's Fmi2Slave. Nothing else in the runtime
depends on the version.
"""

FMI_VERSION = "2.0"
