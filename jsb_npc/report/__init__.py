"""What a reader sees: the document model (Markdown and self-contained HTML), figures, the reproduce report."""

#: set while the jsb-npc command runs (command_process): its figures use matplotlib's own defaults, not a matplotlibrc met on
#: the way (the current folder's, $MATPLOTLIBRC's, $MPLCONFIGDIR's: text.usetex without LaTeX failed every figure,
#: font sizes broke the fixed layout); the Python API draws with the user's settings
MATPLOTLIB_DEFAULTS = False
