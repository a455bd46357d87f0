"""Command-line tools of tref6_ros that are not nodes (``tref6-make-bags``)."""
