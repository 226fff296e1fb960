"""Local credentials for the rig's Zenoh sessions: users, ACL rules, mutual TLS. Imports nothing of
wireclear but `models.errors`."""
