"""The figures of tools/figures.py (docs/figures.md), one module a family: specimen, isotropic,
biaxial, envelope, bond_map and snapshots, each with a draw(figs) taking a common.Figures; and
common, what they share."""
