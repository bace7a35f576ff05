"""``python -m benchmarks.ablation``."""

from benchmarks.ablation.cli import main

raise SystemExit(main())
