"""Fuzzing: cases built from the protocol's own schemas, a driver that sends them over real Zenoh
into a running device process (as the executive, or as an intruder: `driver.run_as`), and the
file-parser fuzzer. Imports `devices.protocol`, `devices.client`, `devices.security` and the
parsers it fuzzes."""
