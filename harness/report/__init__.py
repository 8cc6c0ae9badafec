"""The report of a campaign (page.build): its figures, the thesis's claims, what a 3-link campaign
shows, error-effort fronts, the page."""
