"""MuJoCo emulation of the arm, hand, sensors and articulated objects (imports core, never
the reverse)."""
