"""Files and terminal: atomic writes, progress bars, Markdown tables. No physics."""
