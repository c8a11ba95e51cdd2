int kt_cmd_batch(int argc, char **argv) { (void)argc; (void)argv; return 1; }
