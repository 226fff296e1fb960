"""The thesis's experiment in simulation: trial planning, worker processes, one trial, scoring
against the sim's ground truth, the report and charts. Imports `executive.runtime`."""
