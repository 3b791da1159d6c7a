"""What the tests share: a real dashboard server and raw websocket clients, the hostile visitors, the
reference computations, session files and campaign folders to test with. No test file imports another."""
