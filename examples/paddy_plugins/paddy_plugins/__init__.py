"""Example perception plug-ins for paddysim (see README.md and paddysim's docs/plugins.md)."""
