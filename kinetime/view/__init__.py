"""Playback: the replay as plain data, the real-time player and the standalone page
(:mod:`.replay`), and the ``kinetime view`` command (:mod:`.command`)."""
