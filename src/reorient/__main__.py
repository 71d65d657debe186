"""``python -m reorient`` runs the CLI."""

from reorient.cli import main

raise SystemExit(main())
