"""`python -m executive.cli`: the `wireclear` command."""

from executive.cli.main import main

main()
