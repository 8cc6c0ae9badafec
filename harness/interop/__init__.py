"""Interop: a scenario as FMUs only, its SSP export, the independent engines, the harness beside them."""
