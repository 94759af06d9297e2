"""Editing a synthesis result folder: replace, remove or add semantic gestures; only merge
and decode rerun (:mod:`semgest.edit.result`)."""

from semgest.edit.result import Edit, apply_edits, edit_result, load_result

__all__ = ["Edit", "apply_edits", "edit_result", "load_result"]
