"""The browser dashboard: static files only (index.html, style.css, js/).

A package only so that a non-editable install ships the files as package data next to
``app``; ``app.main.mount_frontend`` serves this folder at ``/``.
"""
