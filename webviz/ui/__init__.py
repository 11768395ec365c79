"""The browser app (the only part of webviz that imports viser)."""
