"""Figures from results; they compute nothing and never change the matplotlib backend."""
