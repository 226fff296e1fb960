"""The executive: the CLI (`cli`), running missions (`runtime`: assembly, tick loop, record,
launching), the thesis's experiment in simulation (`evaluation`), fault injection (`faults`) and
pictures (`pictures`). The only package that imports everything else."""
