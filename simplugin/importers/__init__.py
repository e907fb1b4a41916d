"""Importers of real airports: X-Plane/FlightGear ``apt.dat`` (1000 layout), FlightGear
scenery (``.stg`` placement, ``.xml`` wrappers, AC3D models) and the scene builder that
writes them in the project's glTF convention (see docs/scene.md, "Real airports")."""
