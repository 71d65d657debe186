"""Built-in scenarios and the functions that run them."""
