"""Fuzzing: cases built from the protocol's own schemas, a driver that sends them over real Zenoh
into a running device process, and the file-parser fuzzer. Imports `devices.protocol`,
`devices.client` and the parsers it fuzzes."""
