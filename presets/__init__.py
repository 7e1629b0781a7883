"""The factory bank: bowl, puja and playing presets as TOML files (data, no code), installed as
``singingbowl.bank`` (see ``singingbowl.presets``)."""
