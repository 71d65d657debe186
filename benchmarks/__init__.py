"""Speed and scale benchmarks; each module ``bench_*.py`` has a ``main()`` printing ratios."""
