"""Benchmarks behind ``make bench``: each module ``tref6_ros.benchmarks.<name>`` has ``main(argv)``.

Results go to ``bench/results/`` (markdown tables and PNG figures, each with the command that
made it).
"""
