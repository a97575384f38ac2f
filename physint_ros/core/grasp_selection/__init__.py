"""Task-oriented grasp selection (004): end-state comfort and confidence among candidates."""
