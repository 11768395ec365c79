"""The app's panels, one module each: ``Panel(gui, session)`` builds its widgets (their
callbacks call the session), ``show(...)`` writes what the session computed."""
