"""What a reader sees: the document model (Markdown and self-contained HTML), figures, the reproduce report."""
