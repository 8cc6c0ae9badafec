"""The project's FMUs as files: building them (pythonfmu, the any-host loader), where they are written and
found, and how a process that loaded them ends. Neither the engine (which runs any FMU) nor the study
(which names these FMUs in scenarios): the build needs no scenario, and both read where its files are."""
