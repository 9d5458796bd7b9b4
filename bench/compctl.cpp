// Placeholder main, replaced by the CLI shortly.
int main() { return 0; }
