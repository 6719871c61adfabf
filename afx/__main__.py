"""``python -m afx`` runs the same CLI as the ``afx`` console script."""

from afx.main import app

app()
