"""Whole-body control of the humanoid: Pinocchio model, tasks, contacts, QP and state machine.

Submodules import Pinocchio/ProxSuite themselves; importing this package imports nothing heavy.
"""
