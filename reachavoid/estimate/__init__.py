"""Estimates before anything big is allocated: the memory and time models of every game and the refusals.

They sit with the models (they read a scenario's sizes, and the grid's open-grid band) and below the
solvers, which ask them for the limits.
"""
