"""What a person looks at: rendering, videos, snapshots, panels, plots and the HTML report."""
