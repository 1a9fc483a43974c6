"""Hazard assessment (pure arrays, no Mitsuba): fuzzy engine, terrain characteristics,
T-hazard maps and ground truth (Howard & Seraji 2004, sections II-A to II-C).
"""
