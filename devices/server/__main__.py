"""`python -m devices.server`: the sim device process (see `devices.server.process`)."""

from devices.server.process import main

raise SystemExit(main())
