"""``python -m jaxrl_hrc.studies.curran``: see ``jaxrl_hrc.studies.curran.figures``."""

from jaxrl_hrc.studies.curran.figures import main

raise SystemExit(main())
