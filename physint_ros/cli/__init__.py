"""Command-line tools: physint-plan, physint-run, physint-topic, physint-bench, physint-snapshot."""
