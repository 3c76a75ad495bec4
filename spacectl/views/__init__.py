"""What reads the store: comparison tables, the regression check against baselines, the HTML and Markdown
reports, the paper's published numbers.
"""
