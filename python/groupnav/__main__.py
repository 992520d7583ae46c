"""``python -m groupnav``: points at the package's entry points."""

print("groupnav: python -m groupnav.bench [--json] times the package; see docs/python.md")
