"""The dataset: fetch, validation, parsing, the columnar store, attempts, episodes, windows."""
