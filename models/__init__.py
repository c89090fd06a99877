"""Our models (package://drake_handover), installed as package data of
drake_handover.models; find them with drake_handover.resources.models_dir()."""
