"""Post-processing of the Curran et al. 2016 (DRRL / IDRRL) reproductions: the authors' plotted
metric (``blocks``) and the figures (``figures``), read from run folders of ``jaxrl-hrc run``."""
