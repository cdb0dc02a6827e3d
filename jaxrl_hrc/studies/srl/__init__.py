"""The state-representation study of Ren et al. 2021 (Tables 3-5), config kind ``srl``."""
