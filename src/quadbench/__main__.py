"""``python -m quadbench`` runs the CLI."""

from .cli import main

raise SystemExit(main())
