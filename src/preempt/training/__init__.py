"""Training of the window classifiers: data module, Lightning module, fit, aggregation."""
