"""Fusion (pure arrays, no Mitsuba): map alignment, certainty factors, F-hazard and
certainty maps, and landing-site selection (Howard & Seraji 2004, sections II-D to II-F).
"""
