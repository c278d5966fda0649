# Which base profile the figure sweeps run on: paper (the full settings, `make reproduce`) or smoke
# (small, the same pipeline end to end in a few minutes: the tests switch to it).
profile: paper
