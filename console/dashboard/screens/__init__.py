"""Modal screens: task form, confirmations, prompts and help."""
