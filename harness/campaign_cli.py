"""Subcommands `campaign` and `report` (placeholder until campaigns land)."""


def add_parsers(sub, usage_error):
    """Register the campaign-related subcommands on the argparse subparsers `sub`."""
