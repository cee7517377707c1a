"""Model cards: the shipped weights (``*.pt``) and cards (``*.yaml``: architecture, training data,
measured results, inference defaults), and :mod:`~lit_meshwm.cards.hub`, which finds, reads, verifies
and writes them (no Lightning needed to read one).
"""
