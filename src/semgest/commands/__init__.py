"""The command layer: runs a CLI command's stages and turns their results into the text the
terminal shows. Stages return data; only this package (and :mod:`semgest.cli`) prints."""
