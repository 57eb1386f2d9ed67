"""The virtual rig: renders the world simulation into what the lab instruments would see."""
