"""MCAP recordings as rosbag2 writes them: exact CDR bytes, the recorder, replay, recovery.

``cdr`` (a message's CDR bytes), ``recording`` (McapRecorder, reading back, recovering a
cut file), ``replay`` (republish or print). Imports nothing else of the package.
"""
