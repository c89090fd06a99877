"""The packaged scenarios, installed as drake_handover.scenarios; find them
with drake_handover.resources.scenario_path(name)."""
