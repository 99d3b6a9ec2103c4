"""The scenes shipped with decm_fast (TOML files), installed as ``decm_fast.scenes``."""
