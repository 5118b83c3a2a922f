"""Lumped-parameter vehicle impact models (Pawlus et al.): Kelvin, Maxwell, identification, fits, occupant."""
