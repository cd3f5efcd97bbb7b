"""The paper's study, reproduced from the model."""
