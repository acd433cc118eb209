"""One subpackage per paper section. Each imports the method core, never another experiment."""
