try:
    from shadeview.cli import main
except KeyboardInterrupt:  # a Ctrl-C while the command's modules load: the line it gives later, not a traceback
    import sys

    print("shadeview: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
