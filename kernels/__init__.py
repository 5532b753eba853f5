"""Warp kernels and device functions of warpdem, grouped by concern.

Installed as ``warpdem.kernels``; the orchestration that launches them lives in
:mod:`warpdem` (one thin launcher module per concern).
"""
