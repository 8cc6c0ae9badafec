"""The report: figures, the thesis's claims, error-effort fronts, the page."""
