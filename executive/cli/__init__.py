"""The `wireclear` command line: `main` and one module per subcommand, each imported only when
used. Imports `executive.runtime`, `executive.evaluation`, `executive.faults` and
`executive.pictures`."""
