"""Artefacts written by ``symsusp generate`` from ``derivations/``; do not edit (see manifest.json)."""
