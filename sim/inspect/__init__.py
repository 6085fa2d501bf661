"""Looking at recordings: tables, figures, comparisons, video."""
