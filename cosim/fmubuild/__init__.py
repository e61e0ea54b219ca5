"""Building the project's FMUs: variables, generated C, modelDescription.xml, the archive."""
