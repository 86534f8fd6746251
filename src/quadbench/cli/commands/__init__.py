"""One module per command; each defines ``command(ns) -> int`` (the exit status)."""
